"""The project's own error type: bad input, reported as one line naming the culprit."""


class MimicError(Exception):
    """Input Mimic refuses. str(err) is one line naming the file, object, bone or tag at fault.

    Operators turn it into self.report({'ERROR'}, ...); cli.py prints it and exits 2. Line breaks
    in the message (from a name that holds one) are escaped, so it stays one line.
    """

    def __init__(self, message=""):
        super().__init__(str(message).replace("\r", "\\r").replace("\n", "\\n"))
