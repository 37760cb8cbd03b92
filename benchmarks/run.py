"""The benchmark (the code lives in ``bnptree.bench``; ``bnptree bench`` runs it).

    python benchmarks/run.py [--quick]
"""

import sys

from bnptree.bench import main

if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
