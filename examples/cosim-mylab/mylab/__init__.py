"""An example cosim plugin (docs/extending.md): a scheme, an allocator, a power policy."""
