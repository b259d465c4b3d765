#!/usr/bin/python3
"""Extracts the simulated worlds' textures that Debian ships inside zip archives into one directory.

Sweet Home 3D keeps its textures in /usr/share/sweethome3d/sweethome3d.jar and its furniture libraries'
textures in /usr/share/sweethome3d/furniture/*.sh3f (both zip files). World files refer to the extracted copies
as ${textures}/<name>. Idempotent: a file already extracted with the right size and CRC is left alone, so a
second run changes nothing and prints only a summary.

Usage: scripts/extract_textures.py [--out DIR]
  DIR defaults to $ARDRONE_NAV_TEXTURES, else $ARDRONE_NAV_WS/textures, else <repo>/.ws/textures.
Exit status: 0 when every texture is in DIR, 1 when an archive or a member is missing (the message names the
Debian package to install with scripts/setup).
"""
import argparse
import os
import sys
import tempfile
import zipfile
import zlib

SH3D_JAR = '/usr/share/sweethome3d/sweethome3d.jar'
SH3D_TEX = 'com/eteks/sweethome3d/io/resources/textures/'
FURNITURE = '/usr/share/sweethome3d/furniture/'

# (output name, Debian package, archive, member, licence)
TEXTURES = [
    ('woodenFloor.jpg', 'sweethome3d', SH3D_JAR, SH3D_TEX + 'woodenFloor.jpg', 'GPL-2+'),
    ('oldWoodenFloor.jpg', 'sweethome3d', SH3D_JAR, SH3D_TEX + 'oldWoodenFloor.jpg', 'GPL-2+'),
    ('roughcast.jpg', 'sweethome3d', SH3D_JAR, SH3D_TEX + 'roughcast.jpg', 'GPL-2+'),
    ('smallWhiteBricks.jpg', 'sweethome3d', SH3D_JAR, SH3D_TEX + 'smallWhiteBricks.jpg', 'GPL-2+'),
    ('wallBeigeTile.jpg', 'sweethome3d', SH3D_JAR, SH3D_TEX + 'wallBeigeTile.jpg', 'GPL-2+'),
    ('books1.jpg', 'sweethome3d-furniture', FURNITURE + 'KatorLegaz.sh3f', 'katorlegaz/full-bookcase/books1.jpg',
     'CC-BY-3.0-US (KatorLegaz)'),
    ('books2.jpg', 'sweethome3d-furniture', FURNITURE + 'KatorLegaz.sh3f', 'katorlegaz/full-bookcase/books2.jpg',
     'CC-BY-3.0-US (KatorLegaz)'),
    ('books3.jpg', 'sweethome3d-furniture', FURNITURE + 'KatorLegaz.sh3f', 'katorlegaz/full-bookcase/books3.jpg',
     'CC-BY-3.0-US (KatorLegaz)'),
    ('books4.jpg', 'sweethome3d-furniture', FURNITURE + 'KatorLegaz.sh3f', 'katorlegaz/full-bookcase/books4.jpg',
     'CC-BY-3.0-US (KatorLegaz)'),
    ('rug.jpg', 'sweethome3d-furniture', FURNITURE + 'KatorLegaz.sh3f', 'katorlegaz/oriental-rug/rug.jpg',
     'CC-BY-3.0-US (KatorLegaz)'),
    ('american_oak.jpg', 'sweethome3d-furniture', FURNITURE + 'BlendSwap-CC-0.sh3f',
     'blendswap-cc-0/drawersCabinet/american_oak.jpg', 'CC0 (BlendSwap)'),
    ('marble_14.jpg', 'sweethome3d-furniture', FURNITURE + 'BlendSwap-CC-0.sh3f',
     'blendswap-cc-0/drawersCabinet/marble_14.jpg', 'CC0 (BlendSwap)'),
    ('couch_fabric.jpg', 'sweethome3d-furniture', FURNITURE + 'BlendSwap-CC-0.sh3f',
     'blendswap-cc-0/couch/Plain001.jpg', 'CC0 (BlendSwap)'),
    ('cushion_fabric.jpg', 'sweethome3d-furniture', FURNITURE + 'BlendSwap-CC-0.sh3f',
     'blendswap-cc-0/couch2/Fabric_011_COLOR.jpg', 'CC0 (BlendSwap)'),
    ('table_wood.jpg', 'sweethome3d-furniture', FURNITURE + 'BlendSwap-CC-0.sh3f',
     'blendswap-cc-0/table/Wood_013_COLOR.jpg', 'CC0 (BlendSwap)'),
    ('teak.jpg', 'sweethome3d-furniture', FURNITURE + 'Scopia.sh3f',
     'scopia/wooden_office_teak_table/teak_tile.jpg', 'CC-BY-3.0 (Scopia)'),
    ('chambord.jpg', 'sweethome3d-furniture', FURNITURE + 'Scopia.sh3f', 'scopia/frame1/chambord.jpg',
     'CC-BY-3.0 (Scopia)'),
    ('hoian.jpg', 'sweethome3d-furniture', FURNITURE + 'Scopia.sh3f', 'scopia/frame2/HoiAn.jpg',
     'CC-BY-3.0 (Scopia)'),
    ('curtain.jpg', 'sweethome3d-furniture', FURNITURE + 'Scopia.sh3f', 'scopia/curtain/beige_pattern.jpg',
     'CC-BY-3.0 (Scopia)'),
]


def default_out():
    if os.environ.get('ARDRONE_NAV_TEXTURES'):
        return os.environ['ARDRONE_NAV_TEXTURES']
    if os.environ.get('ARDRONE_NAV_WS'):
        return os.path.join(os.environ['ARDRONE_NAV_WS'], 'textures')
    return os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), '.ws', 'textures')


def file_crc(path):
    crc = 0
    with open(path, 'rb') as f:
        for chunk in iter(lambda: f.read(1 << 16), b''):
            crc = zlib.crc32(chunk, crc)
    return crc & 0xFFFFFFFF


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--out', default=None, help='directory to extract into (default: %s)' % default_out())
    args = parser.parse_args()
    out = args.out or default_out()
    os.makedirs(out, exist_ok=True)
    archives = {}
    written = kept = 0
    problems = []
    for name, package, archive, member, _licence in TEXTURES:
        if archive not in archives:
            try:
                archives[archive] = zipfile.ZipFile(archive)
            except (OSError, zipfile.BadZipFile) as e:
                archives[archive] = None
                problems.append('%s: cannot open (%s); install Debian package %s (scripts/setup)'
                                % (archive, e, package))
        z = archives[archive]
        if z is None:
            continue
        try:
            info = z.getinfo(member)
        except KeyError:
            problems.append('%s: no member %s (Debian package %s changed?)' % (archive, member, package))
            continue
        dest = os.path.join(out, name)
        if os.path.isfile(dest) and os.path.getsize(dest) == info.file_size and file_crc(dest) == info.CRC:
            kept += 1
            continue
        # Write to a temporary file and rename, so an interrupted run never leaves a truncated texture behind.
        fd, tmp = tempfile.mkstemp(dir=out, prefix='.' + name)
        with os.fdopen(fd, 'wb') as f:
            f.write(z.read(member))
        os.replace(tmp, dest)
        written += 1
    for p in problems:
        print('extract_textures: ' + p, file=sys.stderr)
    print('extract_textures: %d extracted, %d already present in %s' % (written, kept, out))
    return 1 if problems else 0


if __name__ == '__main__':
    sys.exit(main())
