# The simulator of the measuring head (issue 3).
