"""The project's own error type: bad input, reported as one line naming the culprit."""


class MimicError(Exception):
    """Input Mimic refuses. str(err) is one line naming the file, object, bone or tag at fault.

    Operators turn it into self.report({'ERROR'}, ...); cli.py prints it and exits 2.
    """
