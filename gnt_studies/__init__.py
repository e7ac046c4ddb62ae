"""Sizing studies: study files, designs and variants, the point runner, the result store, executors, KPIs, the report."""
