"""The field view's one error a command must tell apart (light to import: the CLI catches
it without loading the web server)."""


class ViewAddressError(OSError):
    """The field view's address cannot be listened on (in use, or not this host's)."""
