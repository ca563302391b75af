"""The LeafSystems, in folders by role: one system per module (docs/algorithm.md gives the formulas)."""
