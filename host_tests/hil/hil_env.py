"""What a Python HIL test runs with: the build and source trees (its first two
arguments, `SCRIPT BUILD_DIR SOURCE_DIR ...`, as CMake passes them), the CAN
interface (KIWI_CAN, default vcan0), the programs it starts and the robot
they simulate. Importing it puts the kiwidrive library on the import path."""

import os
import sys
from pathlib import Path

BUILD, SOURCE = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()
sys.path.insert(0, str(SOURCE / "tools" / "kiwidrive"))

IFACE = os.environ.get("KIWI_CAN", "vcan0")
PARAMS = SOURCE / "model/params/ethon-realistic.csv"
FW = BUILD / "tools/kiwi-fw/kiwi-fw"
PLANT = BUILD / "tools/kiwi-plant/kiwi-plant"
IDENT = BUILD / "tools/kiwi-ident/kiwi-ident"
GAINS = BUILD / "tools/kiwi-gains/kiwi-gains"
