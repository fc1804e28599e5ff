"""Many runs at once: sweeps, their executors and the perception benchmark."""
