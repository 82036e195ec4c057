&l												fals		R		*
,	