"""The ``crowdplan`` command line: thin wrappers that parse, load config and call one library function."""
