"""deformbench's test suite. Its folders mirror the package's (tests/physics for
deformbench/physics, ...); the tests of top-level modules sit at this level. Tests named
``*_hostile`` hold the hostile and degenerate inputs a new user may try, one test per case."""
