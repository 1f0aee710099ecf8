#!/usr/bin/env python3
"""usd-core's prim index graph for prims of a stage, one node per line.

Debug aid for src/compose/index.rs: `cargo run --example prim_index -- ROOT PRIM...`
prints luxlint's graph in the same format, so the two can be diffed per prim:

    diff <(python3 tools/prim_index_dump.py root.usda /World/A) \\
         <(cargo run -q --example prim_index -- root.usda /World/A)

Each node (strength order, indented by graph depth) is printed as

    <arc> <root layer, relative to the stage's directory> <site path>
        ns=<namespace depth> sib=<sibling number> r=<restricted depth> [flags]

with flags `inert` (inert or culled), `culled`, `ancestor` (due to an ancestor) and
`specs` (has prim specs). The index is computed by a Pcp cache in USD mode, over the
layer stack `Usd.Stage.Open` makes (with a session layer), with every
payload on the prim's namespace path included, and every payload `Usd.Stage.Open`
loads, as the stage would (the prim need not be active or even exist on the stage).

Usage: prim_index_dump.py ROOT_LAYER PRIM_PATH...
Exit status 3 if usd-core cannot be imported.
"""

import os
import sys

ARC_NAMES = {"ArcTypeRoot": "root", "ArcTypeReference": "reference",
             "ArcTypePayload": "payload", "ArcTypeInherit": "inherit",
             "ArcTypeSpecialize": "specialize", "ArcTypeVariant": "variant",
             "ArcTypeRelocate": "relocate"}


def node_lines(node, scene_dir, depth, out):
    arc = ARC_NAMES.get(str(node.arcType).rsplit(".", 1)[-1], str(node.arcType))
    layer = node.layerStack.identifier.rootLayer.realPath
    flags = []
    if node.isInert:
        flags.append("inert")
    if node.isCulled:
        flags.append("culled")
    if node.IsDueToAncestor():
        flags.append("ancestor")
    if node.hasSpecs:
        flags.append("specs")
    out.append("%s%s %s %s ns=%d sib=%d r=%d%s" % (
        "  " * depth, arc, os.path.relpath(layer, scene_dir), node.path,
        node.namespaceDepth, node.siblingNumAtOrigin,
        node.GetSpecContributionRestrictedDepth(),
        "".join(" " + f for f in flags)))
    for child in node.children:
        node_lines(child, scene_dir, depth + 1, out)


def main(argv):
    if len(argv) < 2:
        print(__doc__.split("Usage: ")[1].splitlines()[0], file=sys.stderr)
        return 2
    try:
        from pxr import Pcp, Sdf, Usd
    except ImportError as error:
        print("usd-core cannot be imported: %s" % error, file=sys.stderr)
        return 3
    root = os.path.realpath(argv[0])
    scene_dir = os.path.dirname(root)
    layer = Sdf.Layer.FindOrOpen(root)
    stage = Usd.Stage.Open(layer)
    # The stage's layer stack: its session layer above the root layer (an arc to the
    # root layer's own file then opens another layer stack), and its resolver context.
    identifier = Pcp.LayerStackIdentifier(layer, stage.GetSessionLayer(),
                                          stage.GetPathResolverContext())
    cache = Pcp.Cache(identifier, usd=True)
    # The payloads a stage opened with every payload loaded includes: a nested index (an
    # inherited class's ancestors, say) meets payloads off the prim's namespace path too.
    loaded = list(stage.GetLoadSet())
    for prim in argv[1:]:
        path = Sdf.Path(prim)
        cache.RequestPayloads(path.GetPrefixes() + loaded, [])
        index, _errors = cache.ComputePrimIndex(path)
        out = ["# %s" % prim]
        node_lines(index.rootNode, scene_dir, 0, out)
        print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
