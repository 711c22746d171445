"""The ``bs-pin`` command line: ``main`` (the registry of commands, the exit codes, the one
error path), ``options`` (the arguments several commands share), one module per command with
``register(subparsers)`` and ``run(args)``. Nothing outside this package imports it."""
