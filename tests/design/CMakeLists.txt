# Tests of design: one ilc_add_test() per module (see cmake/IlcHelpers.cmake).
