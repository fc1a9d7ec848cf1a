"""The ``modalspace`` console script: runs the Rust CLI in this process."""

import sys


def main() -> None:
    from ._native import cli_main

    # The process is the command's: it stops on SIGINT/SIGTERM without a staging folder left.
    sys.exit(cli_main(["modalspace", *sys.argv[1:]], handle_interrupts=True))


if __name__ == "__main__":
    main()
