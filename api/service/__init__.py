"""The service's domain, free of any web framework: the store, the ontology in force,
classification, the live maps and what was said to them, vision, the query language and
its answers. ``api.web`` serves it over HTTP; ``Services`` holds one running service.
"""
