"""``python -m relbeh_cli``: the same as the ``relbeh`` command."""

from relbeh_cli import main

if __name__ == "__main__":
    main()
