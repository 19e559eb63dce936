"""The command line: polyshade.cli.main parses, and each command is one module of this package."""
