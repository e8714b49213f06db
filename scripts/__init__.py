"""Command-line entry points: ``python scripts/<name>.py`` or the console scripts
``porpoise-campaign``, ``porpoise-ride``, ``porpoise-linear-study``, ``porpoise-sensitivity``
(each the same ``main()``). Scripts parse arguments and call the packages' faces."""

__all__: list[str] = []
