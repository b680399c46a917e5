"""Private helpers shared by the blocks: the tick-cache pattern, parameter checks, row maths.

Nothing here is public API; every other package of ``coman_drake`` may import it.
"""
