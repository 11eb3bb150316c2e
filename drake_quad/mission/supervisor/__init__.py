"""The mission's hybrid supervisor (thesis Chapter 5, Fig 5.1): the mode
table and its pure transition function, guards and resets, the state
monitor, the mission logic, the set-point generator, the controller
selector and the Supervisor diagram that joins them."""
