"""mi20's I/O shells: the command line, later the asyncio services (installed as mi20.services)."""

if __name__ != "mi20.services":  # pragma: no cover - guards against a second, top-level import
    raise ImportError("import this package as mi20.services, not as a top-level 'services'")
