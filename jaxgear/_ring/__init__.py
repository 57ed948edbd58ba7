"""The flexible ring: curved Timoshenko beams, the bolted rim and sleeve, its structural compliance."""
