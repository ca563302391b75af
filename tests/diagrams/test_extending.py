"""docs/extending.md works as written: its one module (the block and its config) fills
the estimator slot, and its name in the slot's Union is all its tag needs."""

import dataclasses
import re
import sys
import types
from pathlib import Path
from typing import Union, get_args

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import Simulator

from helpers import REPO
from rmfc.controller_config import EstimatorConfig
from rmfc.diagrams.blocks import MakeStageArgs
from rmfc.diagrams.slots import CheckBlock
from rmfc.scenario import Scenario
from rmfc.schema import ScenarioError, check_fields, check_value, read_yaml, section


def page_module() -> str:
    """The code of the page's sections 1 and 2: its one module."""
    page = (REPO / "docs" / "extending.md").read_text()
    module_text = page[page.index("## 1. The module"):page.index("## 3. Its registration")]
    return "\n".join(re.findall(r"```python\n(.*?)```", module_text, re.S))


def _registered():
    """The page's ``Leaky`` in the Union, once the page has been followed; else None."""
    return next((m for m in get_args(EstimatorConfig) if m.__name__ == "Leaky"), None)


@pytest.fixture(scope="module")
def leaky(request):
    """The page's module (the code of its sections 1 and 2), imported as one module; once
    the page is followed, the module it wrote, which must hold that code."""
    code = page_module()
    if _registered() is not None:
        module = sys.modules[_registered().__module__]
        assert Path(module.__file__).read_text() == code, f"{module.__file__} is not the page's module"
        return module
    module = types.ModuleType("leaky_estimator")
    sys.modules[module.__name__] = module  # dataclasses look their module up
    request.addfinalizer(lambda: sys.modules.pop(module.__name__))
    exec(compile(code, "docs/extending.md", "exec"), module.__dict__)
    return module


def test_the_pages_block_fills_the_estimator_slot_and_leaks_as_its_docstring_says(leaky):
    args = MakeStageArgs(Scenario().with_(**{"payload.mass": 3.0}))
    config = leaky.Leaky(leak=0.01)
    dut = CheckBlock("estimator", config.build(args), 6)
    assert type(dut) is leaky.Leaky.block is leaky.LeakyEstimator
    context = dut.CreateDefaultContext()
    F_mw, F_meas, F_gw = np.arange(6.0), np.full(6, 2.0), np.linspace(-1, 1, 6)
    for name, value in (("F_S_desired", F_mw), ("F_S_measured", F_meas), ("F_S_gravity", F_gw)):
        dut.GetInputPort(name).FixValue(context, value)
    F0 = args.initial_F_S_gravity
    Simulator(dut, context).AdvanceTo(args.compute_offset * 1.5)  # one compare-add
    expected = F0 + (F_mw - (F_meas - F_gw)) - 0.01 * (F0 - F_mw - F_gw)
    np.testing.assert_allclose(dut.GetOutputPort("F_S_applied").Eval(context), expected, rtol=1e-12)


def test_its_name_in_the_union_is_all_its_tag_needs(leaky):
    """Drake's loader and this repository's pre-check both take the tag from the Union."""
    followed = _registered() is not None  # the page followed: its Leaky is in the Union already
    registered = EstimatorConfig if followed else Union[(*get_args(EstimatorConfig), leaky.Leaky)]

    @dataclasses.dataclass
    class Controller:
        estimator: registered = section(get_args(EstimatorConfig)[0])

    loaded = yaml_load_typed(schema=Controller, data="estimator: !Leaky {leak: 0.001}")
    assert loaded.estimator == leaky.Leaky(add_gain=1.0, leak=0.001)
    assert loaded.estimator.tag == "Leaky"
    check_value(read_yaml("!Leaky {leak: 0.001}"), registered, "controller.estimator", {})
    with pytest.raises(ScenarioError, match=r"controller\.estimator\.leak: must be in \[0, 1\), got 1"):
        check_fields(yaml_load_typed(schema=Controller, data="estimator: !Leaky {leak: 1.0}").estimator, "controller.estimator")
    if not followed:
        with pytest.raises(ScenarioError, match="Leaky"):  # unregistered, the tag is unknown
            check_value(read_yaml("!Leaky {leak: 0.001}"), EstimatorConfig, "controller.estimator", {})
