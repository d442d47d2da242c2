"""mi20's wire messages and radio packet codec, without I/O (installed as mi20.protocol)."""

if __name__ != "mi20.protocol":  # pragma: no cover - guards against a second, top-level import
    raise ImportError("import this package as mi20.protocol, not as a top-level 'protocol'")
