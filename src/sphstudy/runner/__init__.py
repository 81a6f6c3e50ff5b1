"""The run machinery: parameters, the time loop and the method interface, the recorder,
checkpoints, the guard, timers, I/O and the command line."""
