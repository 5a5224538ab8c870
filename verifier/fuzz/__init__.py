"""Property-based fuzzing of mate motions (``bvverify fuzz``): strategies, properties, runner, CLI."""
