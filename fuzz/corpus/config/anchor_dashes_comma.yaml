&l												f = 0.5 (z -# A non-mini
---*
,	