"""The names of bake_bench.py's API-minimum rows (api_minimums), shared with bench/report.py,
which reads them from the results: the least Blender's API costs for each span of the bake's
breakdown. No bpy here, so the report can import it outside Blender."""

API_EMPTY = "API minimum: empty operator call (REGISTER, UNDO)"
API_FLOOR_OP = "API minimum: the floor's writes in one operator call (total)"
API_FLOOR_OP_CALL = "API minimum: that operator call around the writes"
API_LOOKUPS = "API minimum: F-curve lookups (FCurves.find per channel)"
API_FOREACH_GET = "API minimum: foreach_get of the keys (co, interpolation)"
API_COPY = "API minimum: action.copy() alone"
API_KEEP = "API minimum: keep original (copy, name, fake users, assign, property)"
API_KEEP_OP = "API minimum: keep original and the floor's writes in one operator call (total)"
API_KEEP_OP_CALL = "API minimum: that operator call around the copies and writes"
