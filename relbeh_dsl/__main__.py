"""``python -m relbeh_dsl``: the same as the ``relbeh`` command."""

from relbeh_dsl.cli import main

if __name__ == "__main__":
    main()
