# Per-field diagnostics of a trial's --records: error vs extent, experience.
import json, sys
import numpy as np
r = json.load(open(sys.argv[1]))
p = r['population']; e = np.array(r['extents'])
err = np.array(p['error']); exp_ = np.array(p['experience']); num = np.array(p['numerosity'])
fit = np.array(p['fitness']); st = np.array(p['stretches'])
print('fields', len(err), 'micro', num.sum())
print('extent median per joint', np.round(np.median(e, 0), 3))
print('stretch median per joint', np.round(np.median(st, 0), 3))
print('stretch min-axis median', np.round(np.median(st.min(1)), 3), 'max-axis median', np.round(np.median(st.max(1)), 3))
vol = np.sum(np.log(st), 1)
print('error quartiles (cm)', np.round(np.percentile(err, [10, 25, 50, 75, 90]), 5))
print('experience quartiles', np.percentile(exp_, [10, 25, 50, 75, 90]))
print('numerosity quartiles', np.percentile(num, [50, 90, 99]), 'max', num.max())
m = exp_ >= 50
if m.sum() > 10:
  from numpy import corrcoef
  print('experienced (>=50):', m.sum())
  print('  corr(log vol, log err)', np.round(corrcoef(vol[m], np.log(err[m] + 1e-12))[0, 1], 3))
  print('  corr(log exp, log err)', np.round(corrcoef(np.log(exp_[m]), np.log(err[m] + 1e-12))[0, 1], 3))
  q = np.percentile(vol[m], [25, 75])
  small = m & (vol <= q[0]); big = m & (vol >= q[1])
  print('  median err smallest-volume quarter', np.median(err[small]), 'largest quarter', np.median(err[big]))
  print('  median extent small quarter', np.round(np.median(e[small], 0), 2))
