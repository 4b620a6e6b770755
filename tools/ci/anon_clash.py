#!/usr/bin/env python3
# Lists names defined in the anonymous namespaces of more than one .cpp file of a library under
# src/ (functions, constants, types): such files cannot share a unity translation unit
# (LVI_UNITY_BUILD, docs/build.md) unless one of them is marked SKIP_UNITY_BUILD_INCLUSION.
# Heuristic (regexes, no parser). Run from the repository root: python3 tools/ci/anon_clash.py
import re,glob,os,collections,sys
def strip(s):
    s=re.sub(r'//[^\n]*','',s); s=re.sub(r'/\*.*?\*/','',s,flags=re.S)
    s=re.sub(r'"(?:\\.|[^"\\])*"','""',s); s=re.sub(r"'(?:\\.|[^'\\])*'","''",s)
    return s
def anon_names(s):
    out=set()
    for m in re.finditer(r'namespace\s*\{',s):
        i=m.end(); d=1; top=[]; cur=[]
        while i<len(s) and d>0:
            c=s[i]
            if c=='{':
                if d==1: top.append(''.join(cur)+'{'); cur=[]
                d+=1
            elif c=='}':
                d-=1
            elif d==1: cur.append(c)
            i+=1
        top.append(''.join(cur))
        txt=' '.join(top)
        for mm in re.finditer(r'([A-Za-z_]\w*)\s*\([^;{}]*\)\s*(?:const\s*)?(?:noexcept\s*)?\{',txt): out.add(mm.group(1))
        for mm in re.finditer(r'(?:constexpr|const)\s+[\w:<>]+\s+([A-Za-z_]\w*)\s*(?:\[[^\]]*\])?\s*[={]',txt): out.add(mm.group(1))
        for mm in re.finditer(r'\b(?:struct|class|enum class|enum)\s+([A-Za-z_]\w*)\s*[{:]',txt): out.add(mm.group(1))
        for mm in re.finditer(r'\busing\s+([A-Za-z_]\w*)\s*=',txt): out.add('using '+mm.group(1))
    kw={'if','for','while','switch','return','sizeof','catch'}
    return out-kw
def skipped(d):
    try: cm=open(d+'CMakeLists.txt').read()
    except OSError: return set()
    out=set()
    for m in re.finditer(r'set_source_files_properties\(([^)]*?)PROPERTIES\s+SKIP_UNITY_BUILD_INCLUSION\s+ON',cm):
        out.update(m.group(1).split())
    return out
bad=0
for d in sorted(glob.glob('src/*/')):
    names=collections.defaultdict(set)
    skip=skipped(d)
    for f in glob.glob(d+'*.cpp'):
        if os.path.basename(f) in skip: continue
        for n in anon_names(strip(open(f).read())): names[n].add(os.path.basename(f))
    # Overloads with different parameters are fine: review each hit (e.g. io's two frameName).
    dup={k:sorted(v) for k,v in names.items() if len(v)>1 and not k.startswith('using ')}
    if dup: print(d, dup); bad+=1
sys.exit(1 if bad else 0)
