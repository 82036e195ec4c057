# Tests of apps: one ilc_add_test() per module (see cmake/IlcHelpers.cmake).
