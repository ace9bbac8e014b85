"""Exceptions that map to the launcher's exit statuses."""

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class AsvError(Exception):
    exit_code = EXIT_FAILURE


class Failure(AsvError):
    """A run-time failure (exit 1)."""

    exit_code = EXIT_FAILURE


class UsageError(AsvError):
    """Bad input or usage (exit 2)."""

    exit_code = EXIT_USAGE


class Interrupted(AsvError):
    """Ctrl-C (SIGINT) or SIGTERM arrived (exit 130)."""

    exit_code = EXIT_INTERRUPTED
