"""The LeafSystems, in folders by role: one system per module, with the config that chooses it in a scenario where it fills a slot (docs/algorithm.md gives the formulas)."""
