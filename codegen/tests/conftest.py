import sys
from pathlib import Path

CODEGEN = Path(__file__).resolve().parents[1]
REPO = CODEGEN.parent
sys.path.insert(0, str(CODEGEN))
