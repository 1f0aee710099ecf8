#!/usr/bin/env python3
"""Differential fuzzing of the USDA reader against usd-core.

Writes seeded, mutated layers to OUT/cases/ and usd-core's verdict for each to
OUT/verdicts.jsonl, one JSON object per line, in case order:

    {"file": "case-1-000042.usda", "parses": true, "error": null,
     "base": "...", "mutations": [...], <layer facts when it parses>}

The layer facts are computed by the conformance oracle
(shared/conformance/oracle.py, imported from its path, not copied), so they
mean what shared/conformance/README.md says. A case that crashes or hangs
usd-core gets {"file": ..., "oracle": "crash"} or {"oracle": "hang"} instead.

Cases are mutations of the small layers of the conformance corpus and of
small generated layers: token deletion, duplication and swaps, inserted
punctuation, keywords and line ends, numbers changed to extremes, byte-level
edits, and truncation. `.usda` cases are read with FindOrOpen, `.sdf` cases
(text with a `#sdf 1.4.32` cookie) with ImportFromString, as the oracle does.

Usage:
    python3 tools/fuzz_reader.py --out DIR [--seed N] [--count N]
        [--corpus DIR] [--oracle PATH] [--max-bytes N]

The same seed and count give the same cases.
"""

import argparse
import json
import os
import random
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_SHARED = os.path.join(HERE, '..', '..', 'shared', 'conformance')

# --------------------------------------------------------------- tokens --

TOKEN_RE = re.compile(r'''
    (?P<comment>\#[^\n]*|//[^\n]*|/\*.*?\*/)
  | (?P<string>"""(?:\\.|[^\\])*?"""|'\'\'(?:\\.|[^\\])*?'\'\'|"(?:\\.|[^"\\\n])*"|'(?:\\.|[^'\\\n])*')
  | (?P<asset>@@@.*?@@@|@[^@\n]*@)
  | (?P<path><[^<>\n]*>)
  | (?P<number>-?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
  | (?P<ident>[A-Za-z_][A-Za-z0-9_:]*)
  | (?P<newline>\r\n|\r|\n)
  | (?P<space>[ \t]+)
  | (?P<punct>.)
''', re.VERBOSE | re.DOTALL)


def tokenize(text):
    return [(m.lastgroup, m.group()) for m in TOKEN_RE.finditer(text)]


PUNCTUATION = list('{}()[]<>=,;:.@"\'#') + ['/*', '*/', '//', '\\', '`', '-', '&']
KEYWORDS = [
    'def', 'over', 'class', 'custom', 'uniform', 'config', 'varying', 'rel',
    'add', 'append', 'prepend', 'delete', 'reorder', 'None', 'none',
    'AnimationBlock', 'variantSet', 'variantSets', 'variants', 'timeSamples',
    'connect', 'default', 'dictionary', 'references', 'payload', 'inherits',
    'specializes', 'kind', 'doc', 'permission', 'symmetryFunction',
    'customData', 'displayUnit', 'subLayers', 'offset', 'scale', 'relocates',
    'nameChildren', 'properties', 'rootPrims', 'prefixSubstitutions',
    'spline', 'inf', 'nan', 'true', 'false', 'public', 'private',
]
TYPE_NAMES = [
    'bool', 'uchar', 'int', 'uint', 'int64', 'uint64', 'half', 'float',
    'double', 'timecode', 'string', 'token', 'asset', 'opaque', 'group',
    'pathExpression', 'int2', 'int3', 'int4', 'half2', 'float2', 'double3',
    'float3', 'color3f', 'point3f', 'normal3f', 'vector3d', 'texCoord2f',
    'float4', 'quath', 'quatf', 'quatd', 'matrix2d', 'matrix3d', 'matrix4d',
    'frame4d', 'Point', 'Vec3f', 'Matrix4d', 'PointFloat', 'notAType',
]
EXTREME_NUMBERS = [
    '0', '-0', '1', '-1', '0.5', '-0.5', '1e10', '1e39', '1e309', '-1e309',
    '1e-400', '4.9e-324', 'inf', '-inf', 'nan', '255', '256', '65504',
    '65520', '2147483647', '2147483648', '-2147483649', '4294967295',
    '4294967296', '9223372036854775807', '9223372036854775808',
    '-9223372036854775808', '-9223372036854775809', '18446744073709551615',
    '18446744073709551616', '1' * 40, '1.', '.5', '-.5', '1e', '1e+', '.',
    '2147483647.5', '-2147483648.9', '-9223372036854775808.0',
    '1.8446744073709552e19',
]
LINE_ENDS = ['\n', '\r', '\r\n', ';', '\n\n', ' ', '\t']


def mutate_tokens(rng, text):
    """One token-level edit; returns (new_text, description)."""
    tokens = tokenize(text)
    if not tokens:
        return text + rng.choice(PUNCTUATION), 'append-punct'
    significant = [i for i, (k, _) in enumerate(tokens)
                   if k not in ('space', 'newline')]
    pick = lambda: rng.choice(significant or list(range(len(tokens))))
    op = rng.choice(['delete', 'duplicate', 'swap', 'swap-near', 'punct',
                     'keyword', 'type', 'line-end', 'number', 'number',
                     'ident', 'string-edit'])
    values = [v for _, v in tokens]
    i = pick()
    if op == 'delete':
        del values[i]
    elif op == 'duplicate':
        values.insert(i, values[i])
    elif op == 'swap':
        j = pick()
        values[i], values[j] = values[j], values[i]
    elif op == 'swap-near':
        j = min(len(values) - 1, i + rng.randint(1, 4))
        values[i], values[j] = values[j], values[i]
    elif op == 'punct':
        values.insert(i + rng.randint(0, 1), rng.choice(PUNCTUATION))
    elif op == 'keyword':
        values.insert(i + rng.randint(0, 1),
                      rng.choice(['', ' ']) + rng.choice(KEYWORDS) +
                      rng.choice(['', ' ']))
    elif op == 'type':
        idents = [k for k, (kind, v) in enumerate(tokens) if kind == 'ident']
        if idents:
            values[rng.choice(idents)] = rng.choice(TYPE_NAMES) + \
                rng.choice(['', '', '[]'])
    elif op == 'line-end':
        values.insert(i + rng.randint(0, 1), rng.choice(LINE_ENDS))
    elif op == 'number':
        numbers = [k for k, (kind, _) in enumerate(tokens) if kind == 'number']
        target = rng.choice(numbers) if numbers else i
        values[target] = rng.choice(EXTREME_NUMBERS)
    elif op == 'ident':
        idents = [v for kind, v in tokens if kind == 'ident']
        targets = [k for k, (kind, _) in enumerate(tokens) if kind == 'ident']
        if idents and targets:
            values[rng.choice(targets)] = rng.choice(idents)
    elif op == 'string-edit':
        strings = [k for k, (kind, _) in enumerate(tokens)
                   if kind in ('string', 'asset', 'path')]
        if strings:
            k = rng.choice(strings)
            v = values[k]
            pos = rng.randint(0, len(v))
            insert = rng.choice(['\\', '\n', '"', "'", '@', '>', '<', ' ',
                                 '/', '.', '{', '=', '}', '[', ']', '..',
                                 '\\n', '\u00e9', '\\\n', '`', ':', '-', '|'])
            values[k] = v[:pos] + insert + v[pos:]
    return ''.join(values), op


def mutate_bytes(rng, data):
    """One byte-level edit (may break UTF-8); returns (new_bytes, description)."""
    if not data:
        return bytes([rng.randrange(256)]), 'byte-insert'
    op = rng.choice(['delete', 'duplicate', 'flip', 'insert', 'truncate'])
    i = rng.randrange(len(data))
    n = rng.randint(1, 16)
    if op == 'delete':
        data = data[:i] + data[i + n:]
    elif op == 'duplicate':
        data = data[:i] + data[i:i + n] + data[i:]
    elif op == 'flip':
        data = data[:i] + bytes([data[i] ^ (1 << rng.randrange(8))]) + \
            data[i + 1:]
    elif op == 'insert':
        data = data[:i] + bytes([rng.choice([0, 9, 10, 13, 32, 0x7f, 0x80,
                                             0xc3, 0xff, rng.randrange(256)])]) + data[i:]
    else:
        data = data[:i]
    return data, 'byte-' + op


# ------------------------------------------------------ generated layers --

def gen_number(rng, integer=False):
    if integer:
        return str(rng.choice([0, 1, -1, 2, 7, 255, 1000, -42]))
    return rng.choice(['0', '1', '-1', '0.5', '2.25', '1e3', '-3.5e-2',
                       '100', '0.1', '7'])


SCALAR_TYPES = {
    'bool': lambda r: r.choice(['true', 'false', '0', '1']),
    'int': lambda r: gen_number(r, True),
    'uint': lambda r: str(r.choice([0, 1, 7, 255])),
    'int64': lambda r: gen_number(r, True),
    'uchar': lambda r: str(r.choice([0, 1, 255])),
    'half': gen_number,
    'float': gen_number,
    'double': gen_number,
    'timecode': gen_number,
    'string': lambda r: r.choice(['"s"', '"two words"', "'q'", '"""tri\nple"""',
                                  '"esc\\"aped"', '""']),
    'token': lambda r: r.choice(['"t"', '"lightLink"', '"a:b"', '""']),
    'asset': lambda r: r.choice(['@a.usda@', '@./tex/x.exr@', '@@@we@ird@@@',
                                 '@@']),
}
TUPLE_TYPES = {'float2': 2, 'float3': 3, 'color3f': 3, 'point3f': 3,
               'double3': 3, 'int3': 3, 'float4': 4, 'quatf': 4, 'half3': 3,
               'texCoord2f': 2, 'normal3f': 3}
MATRIX_TYPES = {'matrix2d': 2, 'matrix3d': 3, 'matrix4d': 4}


def gen_value(rng, ty):
    if ty in SCALAR_TYPES:
        return SCALAR_TYPES[ty](rng)
    if ty in TUPLE_TYPES:
        n = TUPLE_TYPES[ty]
        integer = ty.startswith('int')
        return '(' + ', '.join(gen_number(rng, integer) for _ in range(n)) + ')'
    if ty in MATRIX_TYPES:
        n = MATRIX_TYPES[ty]
        rows = ['(' + ', '.join(gen_number(rng) for _ in range(n)) + ')'
                for _ in range(n)]
        return '(' + ', '.join(rows) + ')'
    raise KeyError(ty)


ALL_VALUE_TYPES = list(SCALAR_TYPES) + list(TUPLE_TYPES) + list(MATRIX_TYPES)


def gen_typed_value(rng, ty, array):
    if not array:
        return gen_value(rng, ty)
    if rng.random() < 0.1:
        # A shaped (nested) list: usd-core flattens it if every level is square.
        rows, cols = rng.randint(1, 3), rng.randint(1, 3)
        return '[' + ', '.join('[' + ', '.join(gen_value(rng, ty) for _ in range(cols)) + ']'
                               for _ in range(rows)) + ']'
    count = rng.choice([0, 1, 2, 3, 5])
    return '[' + ', '.join(gen_value(rng, ty) for _ in range(count)) + ']'


def gen_dictionary(rng, depth=0):
    items = []
    for _ in range(rng.randint(0, 3)):
        key = rng.choice(['a', 'b', '"quoted key"', 'nested', 'x'])
        if depth < 2 and rng.random() < 0.3:
            items.append('dictionary %s = %s' % (key, gen_dictionary(rng, depth + 1)))
        else:
            ty = rng.choice(['int', 'double', 'string', 'token', 'bool',
                             'float3', 'asset'])
            array = rng.random() < 0.2
            items.append('%s%s %s = %s' % (ty, '[]' if array else '', key,
                                           gen_typed_value(rng, ty, array)))
    if not items:
        return '{}'
    sep = rng.choice(['\n', ';\n', '; '])
    return '{\n' + sep.join(items) + '\n}'


def gen_path(rng, prim_path):
    return rng.choice(['</World>', '<../B>', '<.x>', '<B>', '</World.r>',
                       '</A/B.inputs:x>', '<%s>' % prim_path, '</Light>'])


def gen_metadata_block(rng, kind, path):
    items = []
    pool = {
        'prim': ['kind = "component"', 'active = false', 'instanceable = true',
                 'hidden = true', 'documentation = "d"', 'doc = "d"',
                 'prepend apiSchemas = ["ShadowAPI", "LightAPI"]',
                 'apiSchemas = []', 'references = @a.usda@</X>',
                 'prepend references = [</World>, @b.usda@ (offset = 1; scale = 2)]',
                 'payload = @p.usda@', 'inherits = </_class>',
                 'specializes = </_base>', 'variants = {\n string v = "a"\n}',
                 'prepend variantSets = "v"', 'variantSets = ["v", "w"]',
                 'customData = %s' % gen_dictionary(rng), '"comment"',
                 'permission = public', 'symmetryFunction = f',
                 'unknownField = [1, (2, 3), "x"]', 'displayName = "n"',
                 'payload = [@p.usda@</P>, </Q>]', 'add apiSchemas = ["CollectionAPI:a"]',
                 'reorder apiSchemas = ["b", "a"]', 'delete inherits = [</X>, </Y>]',
                 'append specializes = </Z>', 'variants = {\n string v = "`${V}`"\n}',
                 'prefixSubstitutions = { "a": "b", "c": "" }', 'prepend foo = [1, 2]',
                 'instanceable = 0', 'kind = """model"""', 'symmetryFunction = ',
                 'clips = { dictionary c = { asset[] assetPaths = [@a@] } }',
                 'customData = { string p = </A> }', 'inactiveIds = [1, 2]',
                 'doc = """multi\nline"""', 'permission = private',
                 'references = @./ref.usda@</Ref> (offset = -1; scale = 0.5)',
                 'apiSchemas = None', 'unknownField = None', 'hidden = None'],
        'attribute': ['interpolation = "vertex"', 'elementSize = 2',
                      'allowedTokens = ["a", "b"]', 'displayName = "x"',
                      'customData = %s' % gen_dictionary(rng), 'hidden = false',
                      'doc = "attr"', 'connectability = "interfaceOnly"',
                      'colorSpace = "raw"', 'displayUnit = mm',
                      'unknownField = 3', 'weight = 2', 'permission = public',
                      'symmetryFunction = mirror', 'displayUnit = deg',
                      'prepend allowedTokens = ["c"]', 'sdrMetadata = { string a = "b" }',
                      'limits = { dictionary soft = { double min = 0 } }',
                      'renderType = "struct"', '"attr comment"', 'active = None',
                      'interpolation = None'],
        'relationship': ['doc = "rel"', 'noLoadHint = true',
                         'customData = {}', 'displayGroup = "g"'],
        'layer': ['defaultPrim = "World"', 'upAxis = "Y"',
                  'metersPerUnit = 0.01', 'doc = "layer"',
                  'subLayers = [@a.usda@, @b.usda@ (offset = 2)]',
                  'customLayerData = %s' % gen_dictionary(rng),
                  'startTimeCode = 1', 'endTimeCode = 10',
                  'timeCodesPerSecond = 24', '"layer comment"',
                  'framesPerSecond = 24', 'relocates = { </A>: </B>, <C>: <D> }',
                  'subLayers = [@c.usda@ (scale = 2; offset = -3)]',
                  'expressionVariables = { string V = "a" }', 'owner = "me"',
                  'colorConfiguration = @cfg.ocio@', 'framePrecision = 3',
                  'prepend fooList = ["a"]', 'kilogramsPerUnit = 1'],
    }[kind]
    for _ in range(rng.randint(1, 3)):
        items.append(rng.choice(pool))
    sep = rng.choice(['\n    ', ';\n    ', '; '])
    return '(\n    ' + sep.join(items) + '\n)'


PROPERTY_NAMES = ['x', 'inputs:intensity', 'inputs:color', 'radius', 'r',
                  'xformOp:translate', 'primvars:st', 'size', 'outputs:out',
                  'light:filters', 'material:binding', 'proxyPrim']


def gen_property(rng, prim_path, indent, name):
    if rng.random() < 0.2:
        head = rng.choice(['rel', 'custom rel', 'prepend rel', 'delete rel',
                           'varying rel'])
        text = '%s %s' % (head, name)
        explicit = 'prepend' not in head and 'delete' not in head
        if rng.random() < 0.7 or not explicit:
            targets = [gen_path(rng, prim_path),
                       '[%s, %s]' % (gen_path(rng, prim_path), gen_path(rng, prim_path))]
            if explicit:
                targets += ['None', '[]']
            text += ' = ' + rng.choice(targets)
        if 'prepend' not in head and 'delete' not in head and rng.random() < 0.2:
            text += ' ' + gen_metadata_block(rng, 'relationship', prim_path)
        return indent + text
    ty = rng.choice(ALL_VALUE_TYPES)
    array = rng.random() < 0.25
    prefix = rng.choice(['', '', 'uniform ', 'custom ', 'custom uniform '])
    decl = '%s%s%s %s' % (prefix, ty, '[]' if array else '', name)
    form = rng.random()
    if form < 0.6:
        text = decl + ' = ' + (gen_typed_value(rng, ty, array) if rng.random() < 0.9
                               else rng.choice(['None', 'AnimationBlock', '</A>']))
        if rng.random() < 0.25:
            text += ' ' + gen_metadata_block(rng, 'attribute', prim_path)
    elif form < 0.75:
        samples = ',\n'.join('%s%s: %s' % (indent + '    ', gen_number(rng),
                                           gen_typed_value(rng, ty, array))
                             for _ in range(rng.randint(0, 3)))
        text = decl + '.timeSamples = {\n' + samples + '\n' + indent + '}'
    elif form < 0.9:
        op = rng.choice(['', 'prepend ', 'append ', 'delete '])
        sources = [gen_path(rng, prim_path), '[%s]' % gen_path(rng, prim_path)]
        text = op + decl + '.connect = ' + rng.choice(sources + ([] if op else ['None']))
    else:
        text = decl
    return indent + text


PRIM_NAMES = ['A', 'B', 'World', 'Light', 'geo', 'Mesh_1', 'x', '_p', 'Kéy',
              'root', 'Looks', 'mtl']


def gen_prim(rng, parent, depth, name):
    path = parent + '/' + name
    indent = '    ' * depth
    spec = rng.choice(['def', 'def', 'over', 'class'])
    ty = rng.choice(['', '', 'Xform ', 'SphereLight ', 'RectLight ', 'Mesh ',
                     'Scope ', 'DomeLight ', 'Material ', 'Some.Type '])
    out = '%s%s %s"%s"' % (indent, spec, ty, name)
    if rng.random() < 0.5:
        out += ' ' + gen_metadata_block(rng, 'prim', path).replace('\n', '\n' + indent)
    out += '\n%s{\n' % indent
    items = []
    names = rng.sample(PROPERTY_NAMES, rng.randint(0, 4))
    for prop in names:
        items.append(gen_property(rng, path, indent + '    ', prop))
    if rng.random() < 0.2:
        items.append(indent + '    reorder properties = ["x", "r"]')
    if depth < 3:
        for child in rng.sample(PRIM_NAMES, rng.choice([0, 0, 1, 2])):
            items.append(gen_prim(rng, path, depth + 1, child))
    if rng.random() < 0.2:
        variants = []
        for vname in rng.sample(['a', 'b', 'c'], rng.randint(1, 2)):
            body = gen_property(rng, path, indent + '            ',
                                rng.choice(PROPERTY_NAMES))
            variants.append('%s        "%s" {\n%s\n%s        }' % (indent, vname, body, indent))
        items.append('%s    variantSet "v" = {\n%s\n%s    }' % (indent, '\n'.join(variants), indent))
    if rng.random() < 0.15:
        items.append(indent + '    reorder nameChildren = ["B", "A"]')
    out += '\n'.join(items) + ('\n' if items else '') + indent + '}'
    return out


COMMENTS = ['# note', '// note', '/* block */', '/* multi\nline */']


def gen_layer(rng):
    sdf = rng.random() < 0.15
    text = '#sdf 1.4.32\n' if sdf else '#usda 1.0\n'
    if rng.random() < 0.6:
        text += gen_metadata_block(rng, 'layer', '/') + '\n'
    for name in rng.sample(PRIM_NAMES, rng.randint(1, 3)):
        text += '\n' + gen_prim(rng, '', 0, name) + '\n'
    if rng.random() < 0.1:
        text += 'reorder rootPrims = ["B", "A"]\n'
    if rng.random() < 0.3:
        # Comments at line ends (where every statement form allows one).
        lines = text.split('\n')
        for _ in range(rng.randint(1, 3)):
            i = rng.randrange(1, len(lines))
            lines[i] += ' ' + rng.choice(COMMENTS[:2])
        text = '\n'.join(lines)
    if rng.random() < 0.1:
        text = text.replace('\n', '\r\n')
    return text, ('.sdf' if sdf else '.usda')


# ----------------------------------------------------------------- cases --

def corpus_seeds(corpus, max_bytes):
    seeds = []
    for dirpath, dirnames, filenames in os.walk(corpus):
        dirnames.sort()
        for fn in sorted(filenames):
            if not fn.endswith(('.usda', '.usd', '.sdf')):
                continue
            full = os.path.join(dirpath, fn)
            if os.path.getsize(full) > max_bytes:
                continue
            with open(full, 'rb') as f:
                data = f.read()
            if data.startswith(b'PXR-USDC'):
                continue
            rel = os.path.relpath(full, corpus).replace(os.sep, '/')
            seeds.append((rel, data, '.sdf' if fn.endswith('.sdf') else '.usda'))
    return seeds


def make_case(rng, seeds):
    """Returns (bytes, extension, base description, [mutations])."""
    if seeds and rng.random() < 0.5:
        base, data, ext = rng.choice(seeds)
    else:
        text, ext = gen_layer(rng)
        data, base = text.encode('utf-8'), 'generated'
    mutations = []
    count = rng.choice([0, 1, 1, 1, 2, 2, 3])
    if base == 'generated' and count == 0 and rng.random() < 0.5:
        count = 1
    for _ in range(count):
        r = rng.random()
        if r < 0.75:
            try:
                text = data.decode('utf-8')
            except UnicodeDecodeError:
                data, op = mutate_bytes(rng, data)
            else:
                text, op = mutate_tokens(rng, text)
                data = text.encode('utf-8')
        elif r < 0.9:
            data, op = mutate_bytes(rng, data)
        else:
            data, op = data[:rng.randint(0, len(data))], 'truncate'
        mutations.append(op)
    return data, ext, base, mutations


# ---------------------------------------------------------------- oracle --

def load_oracle(path):
    import importlib.util
    spec = importlib.util.spec_from_file_location('conformance_oracle', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def judge(out, oracle_path, start):
    """Child process: appends one verdict line per case from index `start` on."""
    oracle_module = load_oracle(oracle_path)
    cases_dir = os.path.join(out, 'cases')
    oracle = oracle_module.Oracle(cases_dir)
    with open(os.path.join(out, 'manifest.jsonl')) as f:
        manifest = [json.loads(line) for line in f]
    with open(os.path.join(out, 'verdicts.jsonl'), 'a') as sink:
        for entry in manifest[start:]:
            rel = entry['file']
            rec = dict(entry)
            rec.update({'parses': False, 'error': None})
            try:
                layer, how = oracle.open_layer(os.path.join(cases_dir, rel), rel)
            except Exception as e:  # Tf.ErrorException, ValueError, ...
                try:
                    rec['error'] = oracle.error_lines(e)[0]
                except Exception:  # an error text usd-core cut inside a UTF-8 sequence
                    rec['error'] = 'usd-core error (text not decodable)'
            else:
                rec['parses'] = True
                rec['readWith'] = how
                try:
                    rec.update(oracle.layer_facts(layer))
                except Exception:  # e.g. a defaultPrim holding a path: no facts
                    rec = dict(entry)
                    rec['oracle'] = 'facts-error'
                del layer
            sink.write(json.dumps(rec, sort_keys=True, allow_nan=False,
                                  separators=(',', ':')) + '\n')
            sink.flush()
    return 0


def run_judges(out, oracle_path, total, stall_seconds):
    """Runs judge children until every case has a verdict; a crash or a hang
    gives that one case an "oracle" verdict and the next child goes on."""
    verdicts = os.path.join(out, 'verdicts.jsonl')
    with open(os.path.join(out, 'manifest.jsonl')) as f:
        manifest = [json.loads(line) for line in f]
    devnull = open(os.devnull, 'w')

    def done():
        if not os.path.exists(verdicts):
            return 0
        with open(verdicts) as f:
            return sum(1 for _ in f)

    while done() < total:
        start = done()
        child = subprocess.Popen(
            [sys.executable, os.path.abspath(__file__), '--judge', out,
             '--oracle', oracle_path, '--start', str(start)],
            stdout=devnull, stderr=devnull)
        last, last_change = start, time.time()
        while child.poll() is None:
            time.sleep(0.05)
            now = done()
            if now != last:
                last, last_change = now, time.time()
            elif time.time() - last_change > stall_seconds:
                child.kill()
                child.wait()
                break
        finished = done()
        if finished < total and (child.returncode != 0 or finished == last):
            verdict = 'hang' if child.returncode in (-9, None) else 'crash'
            entry = dict(manifest[finished])
            entry['oracle'] = verdict
            with open(verdicts, 'a') as sink:
                sink.write(json.dumps(entry, sort_keys=True) + '\n')
    devnull.close()


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--out', help='output directory (created)')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--count', type=int, default=1000)
    ap.add_argument('--corpus', default=os.path.join(DEFAULT_SHARED, 'layers'))
    ap.add_argument('--oracle', default=os.path.join(DEFAULT_SHARED, 'oracle.py'))
    ap.add_argument('--max-bytes', type=int, default=6000,
                    help='largest corpus layer used as a base')
    ap.add_argument('--stall-seconds', type=float, default=30.0)
    ap.add_argument('--judge', help=argparse.SUPPRESS)
    ap.add_argument('--start', type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args(argv[1:])
    if args.judge:
        return judge(args.judge, args.oracle, args.start)
    if not args.out:
        ap.error('--out is required')
    if not os.path.isfile(args.oracle):
        sys.stderr.write('oracle not found: %s\n' % args.oracle)
        return 2
    seeds = corpus_seeds(args.corpus, args.max_bytes) if os.path.isdir(args.corpus) else []
    cases_dir = os.path.join(args.out, 'cases')
    os.makedirs(cases_dir, exist_ok=True)
    for stale in ('manifest.jsonl', 'verdicts.jsonl'):
        if os.path.exists(os.path.join(args.out, stale)):
            os.remove(os.path.join(args.out, stale))
    with open(os.path.join(args.out, 'manifest.jsonl'), 'w') as manifest:
        for i in range(args.count):
            rng = random.Random('%d:%d' % (args.seed, i))
            data, ext, base, mutations = make_case(rng, seeds)
            name = 'case-%d-%06d%s' % (args.seed, i, ext)
            with open(os.path.join(cases_dir, name), 'wb') as f:
                f.write(data)
            manifest.write(json.dumps({'file': name, 'base': base,
                                       'mutations': mutations}) + '\n')
    run_judges(args.out, os.path.abspath(args.oracle), args.count, args.stall_seconds)
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
