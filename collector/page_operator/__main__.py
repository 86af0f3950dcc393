"""`python -m collector.page_operator`: see `collector.page_operator.cli`."""

from collector.page_operator.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
