# Run /work/shared/peers/yade/prism_cpm.py unchanged (exec in this namespace) and export what the
# cross-check of dem.experiments.material_tests needs, so both codes run the same spheres:
#   $OUT/prism_packing.spheres   (SpherePack.save: x y z r clumpId, metres)
#   $OUT/prism_<mode>_features.json  (negIds, posIds, area, originalLength, dt, n_bonds)
#   $OUT/prism_<mode>_curve.csv  (strain, stress [Pa], as recorded by the script every 20 steps)
# Run: MODE=tension|compression OUT=dir yade -n -x -j1 benchmarks/yade_prism_export.py
import os, json
_script = os.environ.get('PRISM_SCRIPT', '/work/shared/peers/yade/prism_cpm.py')
exec(compile(open(_script).read(), _script, 'exec'))
sp.save(os.path.join(out, 'prism_packing.spheres'))
feat = dict(negIds=[int(i) for i in bb['negIds']], posIds=[int(i) for i in bb['posIds']], area=float(bb['area']),
            originalLength=float(strainer.originalLength), dt=float(O.dt),
            n_bonds=sum(1 for i in O.interactions if i.isReal and i.phys.isCohesive), result=res)
json.dump(feat, open(os.path.join(out, 'prism_%s_features.json' % mode), 'w'))
with open(os.path.join(out, 'prism_%s_curve.csv' % mode), 'w') as fh:
    fh.write('strain,stress_Pa\n')
    for e, s in rows:
        fh.write('%.10g,%.10g\n' % (e, s))
