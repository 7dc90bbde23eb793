<?xml version="1.0"?>
<scene><item/></scene>
