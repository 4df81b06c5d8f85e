"""The paper's statistical study: protocol, sampling, execution, storage and summaries."""
