# Tests of ilc::core, one executable per module.
ilc_add_test(core_common_test SOURCES common_test.cpp LIBS ilc_core_common)
