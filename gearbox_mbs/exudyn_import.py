"""The one place the package imports Exudyn: the build without range checks (5-20 % faster,
EXUDYN_NOTES.md), whose import note on stdout is swallowed. Import `exu` from here."""
import contextlib
import io
import sys

sys.exudynFast = True
with contextlib.redirect_stdout(io.StringIO()):
    import exudyn as exu  # noqa: E402

__all__ = ["exu"]
