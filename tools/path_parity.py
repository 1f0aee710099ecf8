#!/usr/bin/env python3
"""Differential probe of `<path>` parsing: every path form in every position.

Writes one small layer per (position, path form) pair to OUT/cases/, reads each with
usd-core (`Sdf.Layer.FindOrOpen`, as shared/conformance/oracle.py does) and with
`luxlint dump --format json`, and compares whether the layer parses. Where both read it,
the conformance oracle's layer facts (layerMetadata, defaultPrim, rootPrimNames, prims and
properties; the oracle is imported from its path, not copied) are compared too, so a
target anchored differently also shows.

Positions: relationship targets (plain, list, each list op, `.default`), attribute
connections (plain, list, list ops), references and payloads (external and internal),
inherits, specializes, layer relocates (source and target), path values (attribute
defaults, time samples, metadata, dictionaries), plus `defaultPrim` names and
`pathExpression` values, which hold path text in strings. Path forms: prim, property,
namespaced property, target, relational attribute, mapper, mapper argument, expression,
variant selections, relative (`..`, `.`, names), the root, empty `<>`, Unicode and
malformed ones, and nested targets.

usd-core reads in child processes (one batch at a time, then one case at a time for a
batch that dies), so a case that crashes it is reported as "crash", never a verdict.

Prints a summary, then one line per disagreement; with --json, one JSON object per case.
Usage: path_parity.py --luxlint BIN [--out DIR] [--oracle PATH] [--json]
Exit status 1 on a disagreement, 3 if usd-core or the oracle cannot be imported.
"""

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_ORACLE = os.path.join(HERE, '..', '..', 'shared', 'conformance', 'oracle.py')
BATCH = 200

# The spec holding the path is /A/C (its relative paths climb at most two levels); /B,
# /B/C and /D exist so targets and arcs have somewhere to point.
LAYER = '''#usda 1.0
(
{layer_meta}
)

def "A"
{{
    def "C" (
{prim_meta}
    )
    {{
{body}
    }}
}}

def "B"
{{
    def "C"
    {{
    }}
}}

def "D"
{{
}}
'''

# name -> (where: 'body' | 'prim_meta' | 'layer_meta', template with {p} for the path)
POSITIONS = {
    'rel': ('body', 'rel r = <{p}>'),
    'rel-list': ('body', 'rel r = [</D>, <{p}>]'),
    'rel-prepend': ('body', 'prepend rel r = <{p}>'),
    'rel-append': ('body', 'append rel r = [<{p}>]'),
    'rel-delete': ('body', 'delete rel r = <{p}>'),
    'rel-add': ('body', 'add rel r = <{p}>'),
    'rel-reorder': ('body', 'reorder rel r = <{p}>'),
    'rel-default': ('body', 'rel r.default = <{p}>'),
    'connect': ('body', 'float x.connect = <{p}>'),
    'connect-list': ('body', 'float x.connect = [</D.y>, <{p}>]'),
    'connect-prepend': ('body', 'prepend float x.connect = <{p}>'),
    'connect-delete': ('body', 'delete float x.connect = <{p}>'),
    'connect-reorder': ('body', 'reorder float x.connect = [<{p}>]'),
    'reference': ('prim_meta', 'references = @./other.usda@<{p}>'),
    'reference-internal': ('prim_meta', 'prepend references = <{p}>'),
    'payload': ('prim_meta', 'payload = @./other.usda@<{p}>'),
    'payload-internal': ('prim_meta', 'append payload = [<{p}>]'),
    'inherits': ('prim_meta', 'inherits = <{p}>'),
    'inherits-list': ('prim_meta', 'prepend inherits = [</D>, <{p}>]'),
    'specializes': ('prim_meta', 'specializes = <{p}>'),
    'specializes-delete': ('prim_meta', 'delete specializes = <{p}>'),
    'relocates-source': ('layer_meta', 'relocates = {{ <{p}>: </A/Z> }}'),
    'relocates-target': ('layer_meta', 'relocates = {{ </A/C>: <{p}> }}'),
    'prim-relocates': ('prim_meta', 'relocates = {{ <{p}>: <Z> }}'),
    'string-default': ('body', 'string s = <{p}>'),
    'token-samples': ('body', 'token t.timeSamples = {{ 1: <{p}> }}'),
    'attr-metadata': ('body', 'float x = 1 (\n    unknownField = <{p}>\n)'),
    'custom-data': ('body', 'float x = 1 (\n    customData = {{ string a = <{p}> }}\n)'),
    'prim-metadata': ('prim_meta', 'unknownField = <{p}>'),
    'layer-metadata': ('layer_meta', 'unknownField = <{p}>'),
}

# Positions whose text is a string, not a `<path>`: the form without angle brackets.
STRING_POSITIONS = {
    'default-prim': ('layer_meta', 'defaultPrim = "{p}"'),
    'path-expression': ('body', 'pathExpression e = "{p}"'),
}


def nested_target(depth, leaf='/E'):
    """`/B.r[/B.r[...[/E]...]]`, `depth` brackets deep."""
    return '/B.r[' * depth + leaf + ']' * depth


def path_forms():
    forms = [
        # prims, absolute and relative
        '/D', '/B/C', '/Ä/ß', 'D', 'C/X', '..', '../X', '../..', '../../D', '../../..',
        '../../../D', '.', './X', '/', '', '//D', '/D/', '/1D', '/D E', '/D:E', 'D/../X',
        # properties
        '/D.y', '/D.y:z:w', '.y', '../.y', '../../.y', 'X.y', '/.y', '/D.', '/D.y:',
        '/D.y.z', '/D.1y', '/D.y:1z', '/D.ÿ',
        # targets and relational attributes
        '/B.r[/D]', '/B.r[D]', '/B.r[../D]', '/B.r[/D.y]', '/B.r[/D].y', '/B.r[/D].y:z',
        '/B.r[/D.y].z', '/B.r[/D].y[/E]', '/B.r[/D].y[/E].z', '/B.r[/D].y.mapper[/E]',
        '/B.r[/D].y.expression', '/B.r[]', '/B.r[/D', '/B.r[/D]]', '/B[/D]', '/B.r [/D]',
        '/B.r[/D{v=a}E]', '/B.r[/D{v=a}E].y', '/B.r[/D.r[/E]]', '/B.r[/D.r[/E]].y',
        '/B.r[/].y', '/B.r[.].y', '.r[/D].y', '../.r[/D].y',
        # mappers, mapper arguments, expressions
        '/D.y.mapper[/E.z]', '/D.y.mapper[/E]', '/D.y.mapper[/E].a', '/D.y.mapper[/E].a.b',
        '/D.y.mapper[/E].a:b', '/D.y.mapper', '/D.y.mapperx', '/D.y.expression',
        '/D.y.expression.z', '/D.y.expressionx', '/D.mapper[/E]', '/D.expression',
        '.y.mapper[/E]', '/D.y.mapper[/E.z].a',
        # variant selections
        '/D{v=a}', '/D{v=a}E', '/D{v=a}.y', '/D{v=a}{w=b}', '/D{v=}', '/D{v=a}E{w=b}F.y',
        '/D{v=.a}', '/D{ v = a }', '/D{v=a|b-c}', '/D{v-x=a}', '/D{v}', '/D{=a}',
        '/D{v=a.b}', 'X{v=a}', '../X{v=a}Y', '/D{v=a}E.r[/F].y', '/D{v=a}/E',
        # whitespace and other bytes
        ' /D', '/D ', '/D\t', '/D>', '/D<E',
        # nesting
        nested_target(2), nested_target(2, '/E') + '.y', nested_target(20) + '.y',
        nested_target(129) + '.y', nested_target(129), nested_target(1000) + '.y',
        # more kinds behind targets and mappers
        '/B.r[D].y', '/B.r[../D].y', '/B.r[/D].y.mapper[/E].a', '/B.r[/D.y.mapper[/E]].z',
        '/D.y.mapper[/E.r[/F]]', '/D.y.mapper[/E.r[/F]].a', '/D.y[/E]', '../.r[/D]',
        '/D{v=a}.r[/E].y', '/D{v=a}.y.mapper[/E]', '/B.r[/D].y{v=a}', '/B.r[/D]E',
        '/D.y.mapper[/E].a[/F]', '/D.y.expression[/E]', '/B.r[/D.y.expression].z',
        # relative targets, which some positions anchor
        'X.r[D].y', '.r[D].y', '../.r[D].y', '/B.r[../..].y', '/B.r[../../D].y',
        '/B.r[D.r[E]].y', '/B.r[/X.r[E]].y', '/B.r[.y].z', 'X.x.mapper[D.y]',
        '/B.x.mapper[D.y]', '/B.r[D].y.mapper[E]', '/B.r[/D{v=a}E.r[..].z].y',
        '/B.r[/D{v=a}E.r[F].z].y', '../.r[../../..].y', '/B.r[..].y',
    ]
    return forms


def string_forms():
    return ['D', 'A', 'A/C', '/A', 'A.y', '', 'Ä', '1A', 'A B', 'A:B', '/A/C', '//A', '/A//',
            '/A.y', '/A.r[/B]', '/A{v=a}C', '%bad', '/A and /B', '/A /B', '/A//.y']


def cases():
    out = []
    for name, (where, template) in POSITIONS.items():
        for form in path_forms():
            out.append((name, where, template, form))
    for name, (where, template) in STRING_POSITIONS.items():
        for form in string_forms():
            out.append((name, where, template, form))
    return out


def layer_text(where, template, form):
    parts = {'layer_meta': '', 'prim_meta': '', 'body': ''}
    parts[where] = template.format(p=form)
    return LAYER.format(**parts)


# ----------------------------------------------------------- usd-core side --

# The layer facts compared where both read a case.
FIELDS = ('layerMetadata', 'defaultPrim', 'rootPrimNames', 'prims', 'properties')

CHILD = r'''
import json, sys
FIELDS = %r
import importlib.util
spec = importlib.util.spec_from_file_location('oracle', sys.argv[1])
oracle = importlib.util.module_from_spec(spec)
spec.loader.exec_module(oracle)
o = oracle.Oracle(sys.argv[2])
for rel in sys.argv[3:]:
    try:
        rec = o.record(rel)
    except Exception:
        # The oracle could not write usd-core's error out (seen: str() of an error about
        # a non-ASCII path expression fails); the read itself failed all the same.
        rec = {'parses': False, 'error': 'usd-core error (unprintable)'}
    out = {'file': rel, 'parses': rec['parses'], 'error': rec['error']}
    if rec['parses']:
        for key in FIELDS:
            out[key] = rec[key]
    print(json.dumps(out), flush=True)
''' % (FIELDS,)


def usd_core_verdicts(oracle_path, root, files):
    """usd-core's record of each file, by name; "crash" for one that kills it."""
    verdicts = {}

    def run(batch):
        proc = subprocess.run(
            [sys.executable, '-c', CHILD, oracle_path, root] + batch,
            capture_output=True, text=True)
        for line in proc.stdout.splitlines():
            rec = json.loads(line)
            verdicts[rec['file']] = rec
        return proc.returncode == 0

    for i in range(0, len(files), BATCH):
        batch = files[i:i + BATCH]
        if not run(batch):
            for f in batch:
                if f not in verdicts and not run([f]):
                    verdicts.setdefault(f, {'file': f, 'parses': 'crash'})
    return verdicts


def luxlint_verdicts(binary, root, files):
    verdicts = {}
    for i in range(0, len(files), BATCH):
        batch = files[i:i + BATCH]
        proc = subprocess.run([binary, 'dump', '--format', 'json'] +
                              [os.path.join(root, f) for f in batch],
                              capture_output=True, text=True)
        records = [json.loads(line) for line in proc.stdout.splitlines()]
        if len(records) != len(batch):
            raise SystemExit('luxlint dump gave %d records for %d files: %s' %
                             (len(records), len(batch), proc.stderr[-2000:]))
        for f, rec in zip(batch, records):
            verdicts[f] = rec
    return verdicts


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--luxlint', required=True, help='the luxlint binary')
    ap.add_argument('--out', help='where the cases go (default: a temporary directory)')
    ap.add_argument('--oracle', default=DEFAULT_ORACLE)
    ap.add_argument('--json', action='store_true', help='one JSON object per case')
    args = ap.parse_args()

    if importlib.util.find_spec('pxr') is None:
        print('usd-core (pxr) cannot be imported', file=sys.stderr)
        return 3
    if not os.path.isfile(args.oracle):
        print('the oracle is absent: %s' % args.oracle, file=sys.stderr)
        return 3

    out = args.out or tempfile.mkdtemp(prefix='path-parity-')
    root = os.path.join(out, 'cases')
    os.makedirs(root, exist_ok=True)
    with open(os.path.join(root, 'other.usda'), 'w') as f:
        f.write('#usda 1.0\n')
    table = cases()
    files = []
    for i, (name, where, template, form) in enumerate(table):
        rel = 'case-%04d-%s.usda' % (i, name)
        with open(os.path.join(root, rel), 'w', encoding='utf-8') as f:
            f.write(layer_text(where, template, form))
        files.append(rel)

    usd = usd_core_verdicts(os.path.abspath(args.oracle), root, files)
    lux = luxlint_verdicts(args.luxlint, root, files)

    disagreements = []
    crashes = 0
    for rel, (name, _, _, form) in zip(files, table):
        u, l = usd[rel], lux[rel]
        if u['parses'] == 'crash':
            crashes += 1
            verdict = 'crash'
        elif u['parses'] != l['parses']:
            verdict = 'parses'
        elif u['parses'] and any(u[key] != l.get(key) for key in FIELDS):
            verdict = 'fields'
        else:
            verdict = 'agree'
        if verdict in ('parses', 'fields'):
            disagreements.append((rel, name, form, verdict, u, l))
        if args.json:
            print(json.dumps({'file': rel, 'position': name, 'path': form,
                              'usdCore': u['parses'], 'luxlint': l['parses'],
                              'verdict': verdict}, ensure_ascii=False))

    readable = sum(1 for rel in files if usd[rel]['parses'] is True)
    print('%d cases (%d positions x path forms), usd-core reads %d, crashes %d; '
          '%d disagree' % (len(files), len(POSITIONS) + len(STRING_POSITIONS), readable,
                           crashes, len(disagreements)), file=sys.stderr)
    for rel, name, form, verdict, u, l in disagreements:
        print('%s: %s <%s>: usd-core %s, luxlint %s%s' % (
            rel, name, form, u['parses'], l['parses'],
            ' (fields differ)' if verdict == 'fields' else
            '; usd-core: %s; luxlint: %s' % (u.get('error'), l.get('error'))),
            file=sys.stderr)
    return 1 if disagreements else 0


if __name__ == '__main__':
    sys.exit(main())
