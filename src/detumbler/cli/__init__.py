"""The ``detumbler`` command line: one module per subcommand (see :mod:`detumbler.cli.main`)."""
