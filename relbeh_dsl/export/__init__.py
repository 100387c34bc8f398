"""Exporters: IR -> text in other formats (JSON, Graphviz DOT, Mermaid, Promela).

Every exporter is a pure function of the IR whose output is byte-identical across runs
(sorted, no timestamps, no ids from memory addresses).
"""
