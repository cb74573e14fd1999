"""The live 3-D map in the browser (``gcs fly|demo|replay --web``): scene, server, page."""
