// The owner of the tests' precompiled header (test_pch.hpp); it compiles nothing else.
