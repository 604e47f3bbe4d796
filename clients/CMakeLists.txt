add_subdirectory(report)
add_subdirectory(qif)
add_subdirectory(cli)
add_subdirectory(python)
