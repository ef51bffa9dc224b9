from .run import DEFAULT_TOLERANCE, Comparison, compare
