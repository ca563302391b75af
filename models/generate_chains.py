"""Rewrite the chains shipped in models/ (chain12/24/48.urdf) with ``make_chain``'s defaults::

    python -m rmfc.models.generate_chains
"""

from rmfc.models.chain import SHIPPED, make_chain, shipped_path


def main() -> int:
    for n in SHIPPED:
        print(f"wrote {make_chain(n, shipped_path(n))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
