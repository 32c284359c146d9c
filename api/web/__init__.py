"""The HTTP service: the FastAPI app, its dependencies, routers, request and response
models, limits and error handlers, and the web page. The domain it serves is
``api.service``.
"""
