"""Route planning: python-fcl collision world, funnel RRT*, shortcutting, routes.

Entry points: :func:`gcs.planning.route.plan_route` (a whole delivery route),
:class:`gcs.planning.funnel_rrt_star.FunnelRRTStar` (one leg, configured by
:class:`gcs.planning.planner_config.PlannerConfig`),
:class:`gcs.planning.collision_world.CollisionWorld` (exact segment and
clearance queries) and :func:`gcs.planning.world_source.load_world_source`
(cities from a box CSV or a mesh). The search's parts (sampler, node index,
RRT* tree, termination condition) are listed in docs/ARCHITECTURE.md.
"""
