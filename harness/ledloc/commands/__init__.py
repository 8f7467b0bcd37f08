"""The ``ledloc`` command: ``cli`` parses the command line and dispatches to one module per subcommand
(``localize``, ``trace``, ``run``, ``study``, ``check_board``, ``compare_boards``, ``bench``;
``floorplot`` draws ``localize --png``).
"""
