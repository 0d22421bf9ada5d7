"""Robot adapters behind one async interface: mock, virtual (browser page), Pepper/NAO, espeak."""
