"""``python -m tests.golden``: rewrite tests/golden/golden.npz from the current engine."""

from tests.golden import GOLDEN, write

write()
print(f"wrote {GOLDEN}")
