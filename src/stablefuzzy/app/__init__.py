"""The application: configuration, experiments, studies, report and CLI (imports the core, never the reverse)."""
