import sys, numpy as np
from aim_mav.audio import open_recording
from aim_mav.frontend import observe
from aim_mav.formats import read_truth
rec=open_recording(sys.argv[1]); tr=read_truth(rec.manifest.truth_csv)
c0 = rec.manifest.speed_of_sound_m_s
rows=[]
for t,obs in observe(rec):
    for o in obs:
        pl=rec.manifest.array(o.array_id).placement; c=np.array(pl.position_m)
        p=tr.position_at(t)[0]; r=np.linalg.norm(p-c); p=tr.position_at(t-r/c0)[0]
        v=pl.rotation.T@(p-c); az=np.degrees(np.arctan2(v[1],v[0])); el=np.degrees(np.arcsin(v[2]/np.linalg.norm(v)))
        if o.doa is None: continue
        daz=(np.degrees(o.doa.azimuth_rad)-az+180)%360-180; de=np.degrees(o.doa.elevation_rad)-el
        rows.append((t,r,az,el,daz,de,o.doa.quality, len(o.bpf.peaks_hz), tr.motion_at(t)[0], p[2]))
a=np.array([r[:8] for r in rows],float)
fly=a[:,9-0] if False else None
m = np.array([r[9] for r in rows])>0.5
print("frames",len(a),"airborne",m.sum())
for name,mask in (("all",m),("q>0.3",m&(a[:,6]>0.3))):
    print(name, "az err med %.2f p90 %.2f | el err med %.2f (signed med %.2f) p90 %.2f | n %d"%(np.median(abs(a[mask,4])),np.percentile(abs(a[mask,4]),90),np.median(abs(a[mask,5])),np.median(a[mask,5]),np.percentile(abs(a[mask,5]),90),mask.sum()))
# by elevation bins
for lo,hi in ((0,8),(8,12),(12,20),(20,40),(40,90)):
    mm=m&(a[:,3]>=lo)&(a[:,3]<hi)
    if mm.sum(): print(f"el {lo}-{hi}: n {mm.sum()} el err signed med {np.median(a[mm,5]):.2f} abs med {np.median(abs(a[mm,5])):.2f}, az abs med {np.median(abs(a[mm,4])):.2f}")
mot=np.array([r[8] for r in rows]); npk=a[:,7]
for mo in ("hover","vertical","horizontal","yaw"):
    mm=m&(mot==mo)
    if mm.sum(): print(mo, "n_peaks dist", np.bincount(npk[mm].astype(int)))
