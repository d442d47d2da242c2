"""The field in a browser: an aiohttp server that pushes world states to a canvas page over
a WebSocket and carries the page's re-identifications to the estimator."""
