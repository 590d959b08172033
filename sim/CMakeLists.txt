# One folder per task. A task sees the core and the task support (and, for
# its plug-ins, the framework); it never sees another task, and no generic
# code sees it.
add_subdirectory(pendulum)
add_subdirectory(walker)
