"""``python -m stickslip.cli``: the command line."""

from stickslip.cli.main import run

if __name__ == "__main__":
    run()
