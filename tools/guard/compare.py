import json,sys,os,csv
a,b=sys.argv[1],sys.argv[2]
def strip(x):
    if isinstance(x,dict):
        return {k:strip(v) for k,v in x.items() if k not in ('schema','wall_s','wall_s_sum')}
    if isinstance(x,list): return [strip(v) for v in x]
    return x
ok=True
for f in sorted(os.listdir(a)):
    pa,pb=os.path.join(a,f),os.path.join(b,f)
    if os.path.isdir(pa):
        for g in ('runs.csv','summary.json'):
            qa,qb=os.path.join(pa,g),os.path.join(pb,g)
            if g.endswith('.csv'):
                ra=list(csv.reader(open(qa))); rb=list(csv.reader(open(qb)))
                i=ra[0].index('wall_s')
                same=[r[:i]+r[i+1:] for r in ra]==[r[:i]+r[i+1:] for r in rb]
            else:
                ja=json.load(open(qa)); jb=json.load(open(qb))
                same=strip(ja)==strip(jb['summary'] if 'schema' in jb and 'summary' in jb and 'study' not in ja else jb)
            print(('same ' if same else 'DIFF ')+f+'/'+g); ok&=same
        continue
    if not os.path.exists(pb): print('MISSING',f); ok=False; continue
    if f.endswith('.json'):
        ja=json.load(open(pa)); jb=json.load(open(pb))
        def sub(x,y):
            if isinstance(x,dict): return isinstance(y,dict) and all(k in y and sub(v,y[k]) for k,v in x.items())
            if isinstance(x,list): return isinstance(y,list) and len(x)==len(y) and all(sub(u,v) for u,v in zip(x,y))
            return x==y
        same=sub(strip(ja),strip(jb))
        extra=set(jb.keys())-set(ja.keys()) if isinstance(jb,dict) else set()
        print(('same ' if same else 'DIFF ')+f+(' (added: %s)'%sorted(extra) if extra else ''))
    else:
        same=open(pa,'rb').read()==open(pb,'rb').read()
        print(('same ' if same else 'DIFF ')+f)
    ok&=same
print('ALL SAME' if ok else 'DIFFERENCES')
