"""`python -m scoutsim.cli` runs `scout`."""

from scoutsim.cli import main

if __name__ == "__main__":
    main()
