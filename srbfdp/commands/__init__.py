"""The commands: one module each, a library function that reads at the edge, calls the core and
returns a typed, frozen result (see docs/architecture.md). The CLI parses, calls one of them and
prints; batch runs call them in worker processes.
"""
