"""The ``bnptree`` command line (subcommands with ``--help`` each)."""

from __future__ import annotations

import sys

from .outputs import UserError
from .parser import build_parser
from .summary import summary_text

__all__ = ["build_parser", "main", "summary_text"]


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (UserError, ValueError, FileNotFoundError) as exc:
        print(f"bnptree {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"bnptree {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
