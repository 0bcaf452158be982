#!/bin/sh
# A CI step that needs c0 as a number: `-q` prints only the recommended c0 (the first line of
# `c0tool solve`, units of U); `--c0 paper` prints the paper's c0 (34) instead.
# C0TOOL and PYTHON may name another c0tool or interpreter (the test sets both).
set -eu
C0TOOL=${C0TOOL:-c0tool}
PYTHON=${PYTHON:-python3}

c0=$($C0TOOL -q solve --kernel morris --eps 0.01 --layers 16 --re 10)
echo "recommended c0 for the Morris kernel at eps0 = 1 %, N = 16, Re = 10: $c0 U"
paper=$($C0TOOL -q solve --kernel morris --eps 0.01 --layers 16 --re 10 --c0 paper)
echo "the paper's c0 for the same scene: $paper U"

# the recommended number, scaled to a flow with U_max = 2.5 m/s (c0 is in the units of U)
$PYTHON -c "import sys; c0 = float(sys.argv[1]); assert c0 > 0, c0; print(f'c0 = {c0 * 2.5:.4g} m/s')" "$c0"
