"""The interactive comparison page: ``polyshade serve`` (docs/serve.md).

``state`` turns a page's settings (a query string or a JSON object) into a
checked scene and render settings; ``view`` renders one state in every mode
with its truth or reference, its error map and its numbers; ``worker`` owns
the one Renderer, in one thread, and renders only the latest state of each
page; ``app`` is the web server (aiohttp: HTTP and websockets); ``static/``
is the page itself (plain HTML, JavaScript and CSS, no build step).
"""
