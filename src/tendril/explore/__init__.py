"""The browser explorer (planned: issue 14): a local server on 127.0.0.1 over the public API.
Nothing is exported yet; its web stack will load only here."""
