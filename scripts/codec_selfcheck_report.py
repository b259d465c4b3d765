#!/usr/bin/python3
"""Compares what the codec self-check's drone side sent with what navdata_dump and pave_dump decoded."""
import json
import os
import sys


def load(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def main():
    out = sys.argv[1]
    sent = load(os.path.join(out, 'sent.jsonl'))
    navdata = load(os.path.join(out, 'navdata.jsonl'))
    video = load(os.path.join(out, 'video.jsonl'))
    sent_nav = {s['sequence']: s for s in sent if s['kind'] == 'navdata'}
    sent_video = {s['frame_number']: s for s in sent if s['kind'] == 'video'}
    at = [s for s in sent if s['kind'] == 'at']
    problems = []

    modes = {'bootstrap': 0, 'demo': 0, 'full': 0}
    matched = 0
    for p in navdata:
        state = p['state']
        mode = 'bootstrap' if state['navdata_bootstrap'] else ('demo' if state['navdata_demo'] else 'full')
        modes[mode] += 1
        seq = p['header']['sequence']
        s = sent_nav.get(seq)
        if s is None:
            problems.append('navdata sequence %d was decoded but never sent' % seq)
            continue
        if p['size'] != s['size'] or p['header']['ardrone_state'] != s['ardrone_state']:
            problems.append('navdata %d: size/state differ from what was sent' % seq)
            continue
        demo = p['options'].get('demo') if 'options' in p else None
        if demo is not None:
            raw = demo['raw']
            if raw['altitude'] != s['altitude_mm'] or raw['psi'] != s['psi_mdeg'] or raw['vx'] != s['vx_mm_s']:
                problems.append('navdata %d: demo values differ from what was sent' % seq)
                continue
        matched += 1
    full = [p for p in navdata if 'options' in p and len(p['options']) == 28]
    print('navdata: %d packets decoded over UDP (%d bootstrap, %d demo, %d full mode with all 28 options: %d), '
          '%d equal to what the drone side sent' % (len(navdata), modes['bootstrap'], modes['demo'], modes['full'],
                                                    len(full), matched))
    if full:
        last = full[-1]['options']
        d = last['demo']['si']
        print('         last: altitude %.3f m, yaw %.1f deg, vx %.3f m/s, battery %d %%, time option %.6f s'
              % (d['altitude_m'], d['psi_rad'] * 57.29577951308232, d['vx_m_s'],
                 last['demo']['raw']['vbat_flying_percentage'], last['time']['si']['time_s']))
    print('AT:      %d commands parsed by the drone side: %s' % (len(at), ', '.join(
        sorted(set(a['command'] + ('(%s=%s)' % (a['key'], a['value']) if 'key' in a else '') for a in at)))))

    decoded = [v for v in video if v.get('decode', {}).get('status') == 'picture']
    types = {}
    for v in video:
        types[v['header']['frame_type_name']] = types.get(v['header']['frame_type_name'], 0) + 1
        if v['header']['frame_number'] not in sent_video:
            problems.append('video frame %d decoded but never sent' % v['header']['frame_number'])
    pngs = [v['decode']['png'] for v in decoded if os.path.exists(v['decode']['png'])]
    print('video:   %d PaVE frames over TCP (%s), %d decoded to 640x360 PNG in %s' % (
        len(video), ', '.join('%d %s' % (n, t) for t, n in sorted(types.items())), len(pngs),
        os.path.join(out, 'frames')))
    if len(navdata) == 0 or modes['full'] == 0:
        problems.append('no full-mode navdata decoded')
    if matched != len(navdata):
        problems.append('%d of %d navdata packets differ from what was sent' % (len(navdata) - matched, len(navdata)))
    if len(video) == 0 or len(decoded) != len(video):
        problems.append('%d of %d video frames decoded' % (len(decoded), len(video)))
    if problems:
        print('selfcheck: FAILED\n  ' + '\n  '.join(problems[:20]))
        return 1
    print('selfcheck: OK')
    return 0


if __name__ == '__main__':
    sys.exit(main())
