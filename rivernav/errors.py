"""One error type for bad input, so callers can catch rivernav's complaints apart from bugs."""


class RivernavError(ValueError):
    """Bad input to rivernav. The message says what was wrong and how to fix it."""
