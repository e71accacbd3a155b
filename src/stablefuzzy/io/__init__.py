"""File formats: MATLAB ``.fis`` (read and write) and fuzzylite's FLL (write)."""

from stablefuzzy.io.fis import load_fis, save_fis
from stablefuzzy.io.fll import save_fll

__all__ = ["load_fis", "save_fis", "save_fll"]
