"""The ``modalspace`` console script: runs the Rust CLI in this process."""

import sys


def main() -> None:
    from ._native import cli_main

    sys.exit(cli_main(["modalspace", *sys.argv[1:]]))


if __name__ == "__main__":
    main()
