"""Every figure, drawn from result files or arrays; imported only by the CLI and examples."""
