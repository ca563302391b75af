"""The paper's five stages (mass-centre error, servo, wrist gravity model, force-convergent estimator, Jacobian-transpose map), the estimator's ablation and the trajectory source that feeds them."""
